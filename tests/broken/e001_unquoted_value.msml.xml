<?xml version="1.0" encoding="UTF-8"?>
<!-- E001: attribute value without quotes -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale=1/>
    </workflow>
</msml:msml>
