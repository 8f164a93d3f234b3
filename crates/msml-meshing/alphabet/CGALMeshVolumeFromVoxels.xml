<msml:operator xmlns:msml="http://sfb125.de/msml" name="CGALMeshVolumeFromVoxels">
    <meta key="doc">Tetrahedral mesh of a labelled image, by this engine's own mesher (CGAL is not used): the
        boundary of the non-zero voxels (marching cubes at ½ on the indicator) is meshed with the CGAL-style
        criteria, and every tet takes the label of the image point nearest its centroid (the nearest non-zero
        neighbour when that point is background) as cell data Materials. Label interfaces inside the body are
        therefore resolved to one grid spacing, not meshed as surfaces. odt, lloyd, pertube and exude are accepted
        for compatibility.</meta>
    <runtime>
        <rust crate="msml-meshing" operator="CGALMeshVolumeFromVoxels"/>
    </runtime>
    <input>
        <arg name="image" logical="SegmentationImage3D" physical="file.vtk"/>
    </input>
    <output>
        <arg name="mesh" logical="TetrahedralVolume" physical="file.vtk"/>
    </output>
    <parameters>
        <arg name="meshFilename" physical="str" optional="true" target="true"/>
        <arg name="facetAngle" physical="float" exclusiveMin="0" max="30" unit="deg"/>
        <arg name="facetSize" physical="float" exclusiveMin="0" unit="mm"/>
        <arg name="facetDistance" physical="float" exclusiveMin="0" unit="mm"/>
        <arg name="cellRadiusEdgeRatio" physical="float" min="2"/>
        <arg name="cellSize" physical="float" exclusiveMin="0" unit="mm"/>
        <arg name="odt" physical="bool" optional="true" default="false"/>
        <arg name="lloyd" physical="bool" optional="true" default="false"/>
        <arg name="pertube" physical="bool" optional="true" default="false"/>
        <arg name="exude" physical="bool" optional="true" default="false"/>
    </parameters>
</msml:operator>
