<!-- Test-only operator for the broken-file tests: produces a mesh file and a list of floats. -->
<msml:operator xmlns:msml="http://sfb125.de/msml" name="TestSource">
    <meta key="doc">Test source.</meta>
    <input/>
    <output>
        <arg name="mesh" logical="TetrahedralVolume" physical="file.vtk"/>
        <arg name="values" logical="Scalar" physical="vector.float"/>
    </output>
    <parameters>
        <arg name="outFile" physical="str" optional="true" target="true"/>
        <arg name="scale" physical="float"/>
        <arg name="count" physical="int" optional="true" default="3"/>
        <arg name="flag" physical="bool" optional="true" default="false"/>
        <arg name="label" physical="str" optional="true"/>
    </parameters>
</msml:operator>
