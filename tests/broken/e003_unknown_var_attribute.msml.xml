<?xml version="1.0" encoding="UTF-8"?>
<!-- E003: unknown attribute on <var> -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <variables>
        <var name="v" value="1" physical="float" kind="param"/>
    </variables>
</msml:msml>
