<?xml version="1.0" encoding="UTF-8"?>
<!-- W030: an image where a mesh is expected (advisory) -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <TestSource id="src" scale="1"/>
        <TestImageConsumer id="i" image="${src}"/>
    </workflow>
</msml:msml>
