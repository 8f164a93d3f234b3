<?xml version="1.0" encoding="UTF-8"?>
<!-- E024: variables have no ports -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <variables>
        <var name="v" value="a.vtu" physical="vtu"/>
    </variables>
    <workflow>
        <TestVtuConsumer id="c" volume="${v.mesh}"/>
    </workflow>
</msml:msml>
