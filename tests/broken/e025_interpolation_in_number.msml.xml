<?xml version="1.0" encoding="UTF-8"?>
<!-- E025: text around a reference in a float slot -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <variables>
        <var name="v" value="2" physical="float"/>
    </variables>
    <workflow>
        <TestSource id="src" scale="${v}0"/>
    </workflow>
</msml:msml>
