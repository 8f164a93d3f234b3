<msml:operator xmlns:msml="http://sfb125.de/msml" name="ComputeIndicesFromBoxROI">
    <meta key="doc">Indices of the mesh entities inside an axis-aligned box (bounds inclusive). select="points": node
        indices; "elements": cells all of whose nodes are inside; "faces": boundary faces (in the order of
        ExtractSurfaceMesh's triangles) all of whose nodes are inside. Sorted ascending.</meta>
    <runtime>
        <rust crate="msml-generic" operator="ComputeIndicesFromBoxROI"/>
    </runtime>
    <input>
        <arg name="mesh" logical="VolumeMesh" physical="file.vtk"/>
    </input>
    <output>
        <arg name="indices" logical="IndexSet" physical="vector.int"/>
    </output>
    <parameters>
        <arg name="box" physical="vector.float" unit="mm"><meta key="doc">xmin ymin zmin xmax ymax zmax.</meta></arg>
        <arg name="select" physical="string"><meta key="doc">points, elements or faces.</meta></arg>
    </parameters>
</msml:operator>
