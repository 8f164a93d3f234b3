<?xml version="1.0" encoding="UTF-8"?>
<!-- E020: two references glued together -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale="1"/>
        <TestSource id="t" scale="1" label="${src}${src}"/>
    </workflow>
</msml:msml>
