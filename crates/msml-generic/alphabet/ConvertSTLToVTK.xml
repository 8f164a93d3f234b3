<msml:operator xmlns:msml="http://sfb125.de/msml" name="ConvertSTLToVTK">
    <meta key="doc">An STL surface (ascii or binary, vertices welded) as legacy VTK polydata.</meta>
    <runtime>
        <rust crate="msml-generic" operator="ConvertSTLToVTK"/>
    </runtime>
    <input>
        <arg name="STLMesh" logical="TriangularSurface" physical="stl"/>
    </input>
    <output>
        <arg name="VTKMesh" logical="TriangularSurface" physical="file.vtk"/>
    </output>
    <parameters>
        <arg name="targetFilename" physical="str" optional="true" target="true"/>
    </parameters>
</msml:operator>
