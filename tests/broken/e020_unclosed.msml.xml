<?xml version="1.0" encoding="UTF-8"?>
<!-- E020: reference never closed -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale="1"/>
        <TestSource id="t" scale="1" label="x_${src.mesh"/>
    </workflow>
</msml:msml>
