<?xml version="1.0" encoding="UTF-8"?>
<!-- E030: a float list where a VTU file is expected, no converter -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale="1"/>
        <TestVtuConsumer id="c" volume="${src.values}"/>
    </workflow>
</msml:msml>
