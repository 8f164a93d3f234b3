<msml:operator xmlns:msml="http://sfb125.de/msml" name="copyFile">
    <meta key="doc">Copies filename_in to filename_out. With working_directory (the default) filename_out is
        relative to the run's output folder; a destination outside it is refused (E955). filename_out is a
        destination, so it is a string here (MSML typed it vtk, which would make the checker demand that the file
        exist before the copy).</meta>
    <runtime>
        <rust crate="msml-generic" operator="copyFile"/>
    </runtime>
    <input>
        <arg name="filename_in" logical="Mesh" physical="vtk"/>
        <arg name="filename_out" logical="Mesh" physical="str"/>
    </input>
    <output/>
    <parameters>
        <arg name="working_directory" physical="bool" optional="true" default="True"/>
    </parameters>
</msml:operator>
