<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TestBenchPlant" guid="{d0c499c3-3dd0-77ef-c806-0179c173c173}" description="Switchable test bench of higher-order processes P1-P4 (Das et al., 2011) with their reduced SOPTD models" version="0.1.0" generationTool="fopid-fmu 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="TestBenchPlant" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Process switches and on-line reductions"/>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusError" description="Errors"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="100.0" stepSize="0.05"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous" description="Process input (the controller's output), held over each step">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="family" valueReference="1" causality="input" variability="discrete" description="Process: 0 = SOPTD from the soptd_* parameters, 1-4 = P1-P4 (eqs. 3-6), 5 = operating point plantParameter of resources/processes.json">
      <Integer min="0" max="5" start="1"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="plantParameter" valueReference="2" causality="input" variability="discrete" description="n of P1 (integer, 1-40), alpha of P2 (0.01-1) or P4 (0-1.5), T of P3 (0.001-20), the operating point's number (1-N) for family 5">
      <Real start="3.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="soptd_K" valueReference="3" causality="parameter" variability="tunable" description="Gain K of the SOPTD process (family 0)">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="soptd_L" valueReference="4" causality="parameter" variability="tunable" description="Delay L of the SOPTD process (family 0)">
      <Real unit="s" start="0.5"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="soptd_tau1" valueReference="5" causality="parameter" variability="tunable" description="Time constant tau1 of the SOPTD process (family 0)">
      <Real unit="s" start="1.0"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="soptd_tau2" valueReference="6" causality="parameter" variability="tunable" description="Time constant tau2 of the SOPTD process (family 0)">
      <Real unit="s" start="0.5"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="switchMode" valueReference="7" causality="parameter" variability="fixed" description="State after a switch: 1 = at rest under the current u, 0 = zero">
      <Integer min="0" max="1" start="1"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="y" valueReference="10" causality="output" variability="continuous" initial="calculated" description="Process output">
      <Real/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="K" valueReference="11" causality="output" variability="discrete" initial="calculated" description="Gain of the current process's reduced SOPTD model">
      <Real/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="L" valueReference="12" causality="output" variability="discrete" initial="calculated" description="Delay of the reduced SOPTD model">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="tau1" valueReference="13" causality="output" variability="discrete" initial="calculated" description="First time constant of the reduced SOPTD model">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="tau2" valueReference="14" causality="output" variability="discrete" initial="calculated" description="Second time constant of the reduced SOPTD model">
      <Real unit="s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="9" dependencies="" dependenciesKind=""/>
      <Unknown index="10" dependencies="2 3" dependenciesKind="dependent dependent"/>
      <Unknown index="11" dependencies="2 3" dependenciesKind="dependent dependent"/>
      <Unknown index="12" dependencies="2 3" dependenciesKind="dependent dependent"/>
      <Unknown index="13" dependencies="2 3" dependenciesKind="dependent dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="9" dependencies="4 5 6 7 8" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="10" dependencies="2 3 4 5 6 7 8" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="11" dependencies="2 3 4 5 6 7 8" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="12" dependencies="2 3 4 5 6 7 8" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="13" dependencies="2 3 4 5 6 7 8" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
