<msml:operator xmlns:msml="http://sfb125.de/msml" name="ExampleGreeting">
    <meta key="doc">Writes the line "Hello, NAME!" to a text file. The smallest complete operator; it is the example
        of docs/authoring-operators.md.</meta>
    <runtime>
        <rust crate="msml-example-op" operator="ExampleGreeting"/>
    </runtime>
    <input/>
    <output>
        <arg name="greeting" logical="object" physical="TXT"/>
    </output>
    <parameters>
        <arg name="name" physical="str"><meta key="doc">Who is greeted.</meta></arg>
        <arg name="greetingFilename" physical="str" target="true" default="greeting.txt">
            <meta key="doc">Output file, relative to the output folder.</meta>
        </arg>
    </parameters>
</msml:operator>
