<?xml version="1.0" encoding="UTF-8"?>
<!-- E033: run with --strict -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale="1"/>
        <TestImageConsumer id="i" image="${src}"/>
    </workflow>
</msml:msml>
