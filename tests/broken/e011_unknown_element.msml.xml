<?xml version="1.0" encoding="UTF-8"?>
<!-- E011: material element with a typo -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <scene>
        <object id="o">
            <material>
                <region id="r">
                    <linearElasticMaterail youngModulus="1"/>
                </region>
            </material>
        </object>
    </scene>
</msml:msml>
