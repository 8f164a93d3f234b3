<msml:operator xmlns:msml="http://sfb125.de/msml" name="ExtractPointPositions">
    <meta key="doc">The coordinates x y z of the mesh points named by indices, concatenated in index order (mm).</meta>
    <runtime>
        <rust crate="msml-generic" operator="ExtractPointPositions"/>
    </runtime>
    <input>
        <arg name="indices" logical="IndexSet" physical="vector.int"/>
        <arg name="mesh" logical="VolumeMesh" physical="file.vtk"/>
    </input>
    <parameters/>
    <output>
        <arg name="points" logical="Displacement" physical="vector.float"/>
    </output>
</msml:operator>
