<msml:operator xmlns:msml="http://sfb125.de/msml" name="ExampleScale">
    <meta key="doc">Multiplies every value of a numbers file by factor, writes them to a new file and outputs their
        sum. failAfterWrite makes the task fail after it has written part of its output (tests of atomic outputs).</meta>
    <runtime>
        <rust crate="msml-example-op" operator="ExampleScale"/>
    </runtime>
    <input>
        <arg name="numbers" logical="object" physical="TXT"/>
    </input>
    <output>
        <arg name="scaled" logical="object" physical="TXT"/>
        <arg name="sum" logical="Scalar" physical="float"/>
    </output>
    <parameters>
        <arg name="factor" physical="float"><meta key="doc">Multiplier.</meta></arg>
        <arg name="sleep_ms" physical="int" default="0"><meta key="doc">Extra run time in milliseconds (cancellable).</meta></arg>
        <arg name="failAfterWrite" physical="bool" default="false"><meta key="doc">Fail deliberately (E901) after writing half of the output.</meta></arg>
        <arg name="scaledFilename" physical="str" target="true" optional="true">
            <meta key="doc">Output file; default {task id}_scaled.txt.</meta>
        </arg>
    </parameters>
</msml:operator>
