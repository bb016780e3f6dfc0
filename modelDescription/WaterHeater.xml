<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="WaterHeater" guid="{78bef64a-8510-7f33-0931-225372500815}" description="Inline electric water heater: element lag, mixed chamber with a time-varying flow, plug-flow pipe, sensor lag (the nonlinear process of examples/water-heater.toml)" version="0.1.0" generationTool="fopid-fmu 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="WaterHeater" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="kW">
      <BaseUnit kg="1" m="2" s="-3" factor="1000.0"/>
    </Unit>
    <Unit name="L/s">
      <BaseUnit m="3" s="-1" factor="0.001"/>
    </Unit>
    <Unit name="L">
      <BaseUnit m="3" factor="0.001"/>
    </Unit>
    <Unit name="degC">
      <BaseUnit K="1" offset="273.15"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="kJ/(L.K)">
      <BaseUnit kg="1" m="-1" s="-2" K="-1" factor="1000000.0"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusError" description="Errors"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="600.0" stepSize="0.05"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="P" valueReference="0" causality="input" variability="continuous" description="Heating power demanded (the controller's u); the element gives it limited to [0, P_max]">
      <Real unit="kW" start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="q" valueReference="1" causality="input" variability="continuous" description="Flow through the heater, &gt;= 0">
      <Real unit="L/s" start="0.1"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="T_in" valueReference="2" causality="input" variability="continuous" description="Inlet water temperature">
      <Real unit="degC" start="15.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="V_chamber" valueReference="3" causality="parameter" variability="fixed" description="Volume of the well-mixed heating chamber, &gt; 0">
      <Real unit="L" start="0.6"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="V_pipe" valueReference="4" causality="parameter" variability="fixed" description="Volume of the pipe from the chamber to the sensor (plug flow: the delay), &gt;= 0">
      <Real unit="L" start="0.4"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="tau_element" valueReference="5" causality="parameter" variability="fixed" description="Thermal lag of the heating element, &gt;= 0">
      <Real unit="s" start="2.0"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="tau_sensor" valueReference="6" causality="parameter" variability="fixed" description="Lag of the temperature sensor, &gt;= 0">
      <Real unit="s" start="1.5"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="P_max" valueReference="7" causality="parameter" variability="fixed" description="Rated power of the element, &gt;= 0">
      <Real unit="kW" start="36.0"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="rho_cp" valueReference="8" causality="parameter" variability="fixed" description="Volumetric heat capacity of the water, &gt; 0">
      <Real unit="kJ/(L.K)" start="4.186"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="steadyStart" valueReference="9" causality="parameter" variability="fixed" description="true: start at steady state for the inputs at the end of initialization; false: start cold (the element off, all water at T_in)">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="T" valueReference="10" causality="output" variability="continuous" initial="calculated" description="Measured outlet temperature (the sensor's)">
      <Real unit="degC"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="T_chamber" valueReference="11" causality="output" variability="continuous" initial="calculated" description="Temperature in the chamber">
      <Real unit="degC"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="P_applied" valueReference="12" causality="output" variability="continuous" initial="calculated" description="Power the element is given: P limited to [0, P_max]">
      <Real unit="kW"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="delay" valueReference="13" causality="output" variability="continuous" initial="calculated" description="Transport delay now: how long ago the water at the pipe's end left the chamber">
      <Real unit="s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="11" dependencies="" dependenciesKind=""/>
      <Unknown index="12" dependencies="" dependenciesKind=""/>
      <Unknown index="13" dependencies="1" dependenciesKind="dependent"/>
      <Unknown index="14" dependencies="" dependenciesKind=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="11" dependencies="4 5 6 7 8 9 10" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="12" dependencies="4 5 6 7 8 9 10" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="13" dependencies="1 4 5 6 7 8 9 10" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="14" dependencies="4 5 6 7 8 9 10" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
