<?xml version="1.0" encoding="UTF-8"?>
<!-- E005: a variable declared twice -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <variables>
        <var name="v" value="1" physical="float"/>
        <var name="v" value="2" physical="float"/>
    </variables>
</msml:msml>
