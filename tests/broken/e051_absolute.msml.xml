<?xml version="1.0" encoding="UTF-8"?>
<!-- E051: absolute output path -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="a" scale="1" outFile="/tmp/mesh.vtk"/>
    </workflow>
</msml:msml>
