<!-- Test-only operator: consumes an image (logical Image3D). -->
<msml:operator xmlns:msml="http://sfb125.de/msml" name="TestImageConsumer">
    <input>
        <arg name="image" logical="Image3D" physical="file.vtk"/>
    </input>
    <output>
        <arg name="report" physical="txt"/>
    </output>
</msml:operator>
