<?xml version="1.0" encoding="UTF-8"?>
<!-- W037: unknown linear solver -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <environment>
        <solver linearSolver="CGG"/>
    </environment>
</msml:msml>
