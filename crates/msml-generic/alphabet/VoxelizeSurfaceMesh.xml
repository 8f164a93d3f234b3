<msml:operator xmlns:msml="http://sfb125.de/msml" name="VoxelizeSurfaceMesh">
    <meta key="doc">A binary image of a closed surface: point scalar 1 at grid points inside (generalised winding
        number ≥ 1/2), 0 outside. The grid is the surface's bounding box grown by additionalIsotropicMargin, with
        resolution points along its longest side or isotropicVoxelSize spacing; or the grid of
        referenceCoordinateGrid. disableFillHoles is accepted for compatibility (the winding number closes small
        holes by construction).</meta>
    <runtime>
        <rust crate="msml-generic" operator="VoxelizeSurfaceMesh"/>
    </runtime>
    <input>
        <arg name="surfaceMesh" logical="TriangularSurface" physical="file.vtk"/>
    </input>
    <output>
        <arg name="image" logical="VectorImage3D" physical="file.vtk"/>
    </output>
    <parameters>
        <arg name="targetImageFilename" physical="string" optional="true" target="true"/>
        <arg name="resolution" physical="int" optional="true" default="0" min="0"/>
        <arg name="isotropicVoxelSize" physical="float" optional="true" default="0.0" min="0" unit="mm"/>
        <arg name="referenceCoordinateGrid" physical="file.vtk" optional="true"/>
        <arg name="disableFillHoles" physical="bool" optional="true" default="false"/>
        <arg name="additionalIsotropicMargin" physical="float" optional="true" default="0.0" min="0" unit="mm"/>
    </parameters>
</msml:operator>
