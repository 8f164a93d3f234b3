<?xml version="1.0" encoding="UTF-8"?>
<!-- E031: a fractional value for an int is never truncated -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale="1" count="3.5"/>
    </workflow>
</msml:msml>
