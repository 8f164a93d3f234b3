<?xml version="1.0" encoding="UTF-8"?>
<!-- E022: a variable and a task share an id -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <variables>
        <var name="src" value="a.vtu" physical="vtu"/>
    </variables>
    <workflow>
        <TestSource id="src" scale="1"/>
        <TestVtuConsumer id="c" volume="${src}"/>
    </workflow>
</msml:msml>
