<msml:operator xmlns:msml="http://sfb125.de/msml" name="ExtractAllSurfacesByMaterial">
    <meta key="doc">The boundary of every material region of a tetrahedral mesh as triangle cells carrying the
        region's material id, oriented outward from the region: an interface between two materials gives two
        triangles, one for each normal direction. cut="false" writes the tets followed by these triangles, cut="true"
        the triangles only.</meta>
    <runtime>
        <rust crate="msml-generic" operator="ExtractAllSurfacesByMaterial"/>
    </runtime>
    <input>
        <arg name="meshIn" logical="VolumeMesh" physical="file.vtk"/>
    </input>
    <output>
        <arg name="meshOut" logical="VolumeMesh" physical="file.vtk"/>
    </output>
    <parameters>
        <arg name="meshOutFilename" physical="str" optional="true" target="true"/>
        <arg name="cut" physical="bool" optional="true" default="false">
            <meta key="doc">Write the interface triangles without the tets.</meta>
        </arg>
    </parameters>
</msml:operator>
