<?xml version="1.0" encoding="UTF-8"?>
<!-- E080: run with --set nosuch=1 -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow/>
</msml:msml>
