<?xml version="1.0" encoding="UTF-8"?>
<!-- E012: attribute that is no slot of the operator -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scael="1"/>
    </workflow>
</msml:msml>
