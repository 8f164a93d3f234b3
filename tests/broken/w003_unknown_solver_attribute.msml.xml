<?xml version="1.0" encoding="UTF-8"?>
<!-- W003: unknown solver attribute (hf3_* would be fine) -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <environment>
        <solver linearSolver="CG" tolerance="1e-6" hf3_x="1"/>
    </environment>
</msml:msml>
