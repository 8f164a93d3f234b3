<?xml version="1.0" encoding="UTF-8"?>
<!-- E001: an element is never closed -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale="1">
    </workflow>
</msml:msml>
