<msml:operator xmlns:msml="http://sfb125.de/msml" name="ExampleSeriesSum">
    <meta key="doc">A streaming consumer: reads the steps of a series as they appear and writes the running sum
        after each step. Its input `series` is registered as a streaming input, so it starts while the producer
        still runs.</meta>
    <runtime>
        <rust crate="msml-example-op" operator="ExampleSeriesSum"/>
    </runtime>
    <input>
        <arg name="series" logical="object" physical="file"/>
    </input>
    <output>
        <arg name="sums" logical="object" physical="TXT"/>
    </output>
    <parameters>
        <arg name="sumsFilename" physical="str" target="true" default="series_sums.txt">
            <meta key="doc">Output file.</meta>
        </arg>
    </parameters>
</msml:operator>
