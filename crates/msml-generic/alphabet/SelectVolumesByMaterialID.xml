<msml:operator xmlns:msml="http://sfb125.de/msml" name="SelectVolumesByMaterialID">
    <meta key="doc">The cells whose material id is in group, with their nodes (renumbered in ascending original order)
        and all point and cell arrays; the point array OriginalPointIds maps back to the input's nodes.</meta>
    <runtime>
        <rust crate="msml-generic" operator="SelectVolumesByMaterialID"/>
    </runtime>
    <input>
        <arg name="mesh" logical="VolumeMesh" physical="file.vtk"/>
    </input>
    <parameters>
        <arg name="selectedVolumesFilename" physical="str" logical="VolumeMesh" target="true">
            <meta key="doc">The output file (relative to the output folder).</meta>
        </arg>
        <arg name="group" physical="vector.int"><meta key="doc">Material ids to keep.</meta></arg>
    </parameters>
    <output>
        <arg name="selectedVolumes" logical="VolumeMesh" physical="file.vtk"/>
    </output>
</msml:operator>
