<?xml version="1.0" encoding="UTF-8"?>
<!-- E037: run with --strict -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <environment>
        <solver linearSolver="CGG"/>
    </environment>
</msml:msml>
