<!-- Test-only operator: consumes a VTU volume, writes a VTP surface. -->
<msml:operator xmlns:msml="http://sfb125.de/msml" name="TestVtuConsumer">
    <input>
        <arg name="volume" logical="VolumeMesh" physical="vtu"/>
    </input>
    <output>
        <arg name="surface" logical="SurfaceMesh" physical="vtp"/>
    </output>
    <parameters>
        <arg name="surfaceFile" physical="str" optional="true" target="true"/>
    </parameters>
</msml:operator>
