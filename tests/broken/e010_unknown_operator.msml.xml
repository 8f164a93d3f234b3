<?xml version="1.0" encoding="UTF-8"?>
<!-- E010: operator name with a typo -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSorce id="src" scale="1"/>
    </workflow>
</msml:msml>
