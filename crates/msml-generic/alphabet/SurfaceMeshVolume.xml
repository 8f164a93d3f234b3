<msml:operator xmlns:msml="http://sfb125.de/msml" name="SurfaceMeshVolume">
    <meta key="doc">The volume enclosed by a closed, outward-oriented triangle surface (divergence theorem), in mm³.</meta>
    <runtime>
        <rust crate="msml-generic" operator="SurfaceMeshVolume"/>
    </runtime>
    <input>
        <arg name="mesh" logical="TriangularSurface" physical="file.vtk"/>
    </input>
    <output>
        <arg name="volume" physical="float"/>
    </output>
</msml:operator>
