<?xml version="1.0" encoding="UTF-8"?>
<!-- E051: output path leaves the output folder -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="a" scale="1" outFile="../mesh.vtk"/>
    </workflow>
</msml:msml>
