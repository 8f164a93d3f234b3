<?xml version="1.0" encoding="UTF-8"?>
<!-- E032: unknown physical type of a variable -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <variables>
        <var name="v" value="a.vtk" physical="vtkk"/>
    </variables>
</msml:msml>
