<msml:operator xmlns:msml="http://sfb125.de/msml" name="ExampleSeries">
    <meta key="doc">A streaming producer: writes steps text files (step k holds k*k) one by one into a ParaView
        .pvd series, sleep_ms apart, following the streaming protocol of docs/authoring-operators.md.</meta>
    <runtime>
        <rust crate="msml-example-op" operator="ExampleSeries"/>
    </runtime>
    <input/>
    <output>
        <arg name="series" logical="object" physical="file"/>
    </output>
    <parameters>
        <arg name="steps" physical="int"><meta key="doc">Number of steps (1 to 10000).</meta></arg>
        <arg name="sleep_ms" physical="int" default="0"><meta key="doc">Pause before each step.</meta></arg>
        <arg name="seriesFilename" physical="str" target="true" default="series/series.pvd">
            <meta key="doc">The .pvd index; step files go next to it.</meta>
        </arg>
    </parameters>
</msml:operator>
