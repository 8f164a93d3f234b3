<msml:operator xmlns:msml="http://sfb125.de/msml" name="TetgenCreateVolumeMesh">
    <meta key="doc">Tetrahedral mesh of a closed surface, by this engine's own mesher (msml-meshing: restricted
        Delaunay refinement with sliver removal; TetGen itself is not used). The surface is resampled at its mean edge
        length, or finer where maxTetVolumeOrZero asks for smaller tets (edge of the regular tet of that volume);
        maxEdgeRadiusRatio bounds the cells' radius-edge ratio (≥ 2); minDihedralAngleDegrees > 0 sets the sliver
        threshold (0: the mesher's 6°). preserveBoundary and the optimization switches are accepted for
        compatibility: the boundary is reproduced within a quarter of the facet size. Cell data Materials = 1.</meta>
    <runtime>
        <rust crate="msml-meshing" operator="TetgenCreateVolumeMesh"/>
    </runtime>
    <input>
        <arg name="surfaceMesh" logical="TriangularSurface" physical="vtk"/>
    </input>
    <output>
        <arg name="mesh" logical="Mesh" physical="vtk"/>
    </output>
    <parameters>
        <arg name="targetMeshFilename" physical="str" optional="true" target="true"/>
        <arg name="preserveBoundary" physical="bool"/>
        <arg name="maxEdgeRadiusRatio" physical="float" optional="true" default="2.0" min="2"/>
        <arg name="minDihedralAngleDegrees" physical="int" optional="true" default="0" min="0" max="29" unit="deg"/>
        <arg name="maxTetVolumeOrZero" physical="float" optional="true" default="0" min="0" unit="mm³"/>
        <arg name="optimizationLevel" physical="int" optional="true" default="2"/>
        <arg name="optimizationUseEdgeAndFaceFlips" physical="bool" optional="true" default="true"/>
        <arg name="optimizationUseVertexSmoothing" physical="bool" optional="true" default="true"/>
        <arg name="optimizationUseVertexInsAndDel" physical="bool" optional="true" default="true"/>
    </parameters>
</msml:operator>
