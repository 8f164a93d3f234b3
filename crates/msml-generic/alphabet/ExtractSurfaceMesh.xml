<msml:operator xmlns:msml="http://sfb125.de/msml" name="ExtractSurfaceMesh">
    <meta key="doc">The outer surface of a tetrahedral mesh: every face used by one tet, oriented outward, in the
        order (owning tet, local face); point array OriginalPointIds maps back to the volume mesh's nodes.</meta>
    <runtime>
        <rust crate="msml-generic" operator="ExtractSurfaceMesh"/>
    </runtime>
    <input>
        <arg name="mesh" logical="VolumeMesh" physical="file.vtk"/>
    </input>
    <parameters>
        <arg name="targetSurfaceMeshFilename" physical="str" optional="true" target="true"/>
    </parameters>
    <output>
        <arg name="surfaceOut" logical="SurfaceMesh" physical="file.vtk"/>
    </output>
</msml:operator>
