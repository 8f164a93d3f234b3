<?xml version="1.0" encoding="UTF-8"?>
<!-- E062: run with --exporter nosuch -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <scene>
        <object id="o"/>
    </scene>
</msml:msml>
