<?xml version="1.0" encoding="UTF-8"?>
<!-- E020: no whitespace inside braces -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale="1"/>
        <TestVtuConsumer id="c" volume="${ src }"/>
    </workflow>
</msml:msml>
