<?xml version="1.0" encoding="UTF-8"?>
<!-- W031: unknown logical type -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <variables>
        <var name="v" value="a.vtk" physical="vtk" logical="TetrahedralVolumee"/>
    </variables>
</msml:msml>
