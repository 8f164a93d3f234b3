<?xml version="1.0" encoding="UTF-8"?>
<!-- E021: reference to an id that does not exist -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale="1"/>
        <TestVtuConsumer id="c" volume="${srcc}"/>
    </workflow>
</msml:msml>
