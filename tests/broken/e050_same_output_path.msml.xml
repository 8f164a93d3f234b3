<?xml version="1.0" encoding="UTF-8"?>
<!-- E050: two tasks write the same file -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="a" scale="1" outFile="mesh.vtk"/>
        <TestSource id="b" scale="2" outFile="mesh.vtk"/>
    </workflow>
</msml:msml>
