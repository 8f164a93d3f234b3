<msml:operator xmlns:msml="http://sfb125.de/msml" name="ExampleNumbers">
    <meta key="doc">Writes the arithmetic sequence start, start+step, … (count values, one per line) to a text file.
        sleep_ms delays the task so that tests can observe parallel execution.</meta>
    <runtime>
        <rust crate="msml-example-op" operator="ExampleNumbers"/>
    </runtime>
    <input/>
    <output>
        <arg name="numbers" logical="object" physical="TXT"/>
    </output>
    <parameters>
        <arg name="count" physical="int"><meta key="doc">Number of values (0 to 1000000).</meta></arg>
        <arg name="start" physical="float" default="0"><meta key="doc">First value.</meta></arg>
        <arg name="step" physical="float" default="1"><meta key="doc">Increment.</meta></arg>
        <arg name="sleep_ms" physical="int" default="0"><meta key="doc">Extra run time in milliseconds (cancellable).</meta></arg>
        <arg name="numbersFilename" physical="str" target="true" optional="true">
            <meta key="doc">Output file; default {task id}_numbers.txt.</meta>
        </arg>
    </parameters>
</msml:operator>
