<?xml version="1.0" encoding="UTF-8"?>
<!-- E016: run with --alphabet tests/broken/alphabet_dup -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow/>
</msml:msml>
