<msml:operator xmlns:msml="http://sfb125.de/msml" name="ComputeIndicesFromMaterialId">
    <meta key="doc">Indices of the mesh entities of one material (cell array Materials, MaterialIds or Material Id).
        type="elements": the cells with material num; "points" (also "points_experimental"): their nodes;
        "faces": the boundary faces (ExtractSurfaceMesh order) whose cell has material num. Sorted ascending.</meta>
    <runtime>
        <rust crate="msml-generic" operator="ComputeIndicesFromMaterialId"/>
    </runtime>
    <input>
        <arg name="mesh" logical="VolumeMesh" physical="file.vtk"/>
    </input>
    <output>
        <arg name="indices" logical="IndexSet" physical="vector.int"/>
    </output>
    <parameters>
        <arg name="num" physical="int"><meta key="doc">The material id.</meta></arg>
        <arg name="type" physical="string"><meta key="doc">faces, elements or points.</meta></arg>
    </parameters>
</msml:operator>
