<?xml version="1.0" encoding="UTF-8"?>
<!-- E013: required input volume missing -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestVtuConsumer id="c"/>
    </workflow>
</msml:msml>
