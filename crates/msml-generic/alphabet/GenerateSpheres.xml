<msml:operator xmlns:msml="http://sfb125.de/msml" name="GenerateSpheres">
    <meta key="doc">Closed, outward-oriented UV spheres (two poles, phiResolution-2 latitude rings of thetaResolution
        points, as vtkSphereSource), one per centre, in one surface.</meta>
    <runtime>
        <rust crate="msml-generic" operator="GenerateSpheres"/>
    </runtime>
    <input/>
    <output>
        <arg name="targetsurface" logical="TriangularSurface" physical="file.vtk"/>
    </output>
    <parameters>
        <arg name="centers" physical="vector.float" unit="mm"><meta key="doc">x y z of each centre.</meta></arg>
        <arg name="radius" physical="float" optional="true" default="10" exclusiveMin="0" unit="mm"/>
        <arg name="thetaResolution" physical="int" optional="true" default="8" min="3"/>
        <arg name="phiResolution" physical="int" optional="true" default="8" min="3"/>
        <arg name="outFilename" physical="str" optional="true" target="true"/>
    </parameters>
</msml:operator>
