<msml:operator xmlns:msml="http://sfb125.de/msml" name="ExampleReport">
    <meta key="doc">Joins two numbers files into a report with their value counts, sums and the total.</meta>
    <runtime>
        <rust crate="msml-example-op" operator="ExampleReport"/>
    </runtime>
    <input>
        <arg name="first" logical="object" physical="TXT"/>
        <arg name="second" logical="object" physical="TXT"/>
    </input>
    <output>
        <arg name="report" logical="object" physical="TXT"/>
        <arg name="total" logical="Scalar" physical="float"/>
    </output>
    <parameters>
        <arg name="reportFilename" physical="str" target="true" default="report.txt">
            <meta key="doc">Output file.</meta>
        </arg>
    </parameters>
</msml:operator>
