<!-- Test-only operator: mesh in, mesh out (same type, so it can be chained, even into a cycle). -->
<msml:operator xmlns:msml="http://sfb125.de/msml" name="TestFilter">
    <input>
        <arg name="mesh" logical="Mesh" physical="file.vtk"/>
    </input>
    <output>
        <arg name="filtered" logical="Mesh" physical="file.vtk"/>
    </output>
    <parameters>
        <arg name="filteredFile" physical="str" optional="true" target="true"/>
    </parameters>
</msml:operator>
