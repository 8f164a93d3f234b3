<?xml version="1.0" encoding="UTF-8"?>
<!-- E014: fixedConstraint without indices -->
<msml:msml xmlns:msml="http://sfb125.de/msml">
    <scene>
        <object id="o">
            <constraints>
                <constraint name="c" forStep="${s1}">
                    <fixedConstraint/>
                </constraint>
            </constraints>
        </object>
    </scene>
    <environment><simulation><step name="s1" dt="0.1" iterations="2"/></simulation></environment>
</msml:msml>
