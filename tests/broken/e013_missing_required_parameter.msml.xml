<?xml version="1.0" encoding="UTF-8"?>
<!-- E013: required parameter scale missing -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" count="2"/>
    </workflow>
</msml:msml>
