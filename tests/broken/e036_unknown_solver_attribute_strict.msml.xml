<?xml version="1.0" encoding="UTF-8"?>
<!-- E036: run with --strict -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <environment>
        <solver linearSolver="CG" tolerance="1e-6"/>
    </environment>
</msml:msml>
