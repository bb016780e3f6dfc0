<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="SoptdEstimator" guid="{2566c72e-5cc1-e867-2496-9ad28ddb6b7e}" description="Online closed-loop identification of the SOPTD model of eq. 2 from u and y: state-variable-filter least squares with a bank of delays, excitation-gated forgetting, the last good model held" version="0.1.0" generationTool="fopid-fmu 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="SoptdEstimator" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusError" description="Errors"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="600.0" stepSize="0.05"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous" description="The process input as applied (the controller's output, held over each step)">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="y" valueReference="1" causality="input" variability="continuous" description="The measured process output">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="samplePeriod" valueReference="2" causality="parameter" variability="fixed" description="Period of the identification grid (any communication step is resampled to it), &gt; 0">
      <Real unit="s" start="0.05"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="bandwidth" valueReference="3" causality="parameter" variability="fixed" description="Bandwidth of the state-variable filter, about the loop's crossover; bandwidth * samplePeriod &lt;= 1">
      <Real unit="rad/s" start="1.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="maxDelay" valueReference="4" causality="parameter" variability="fixed" description="Largest delay the bank considers, &gt;= 0 (maxDelay / samplePeriod &lt;= 65533)">
      <Real unit="s" start="40.0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="delays" valueReference="5" causality="parameter" variability="fixed" description="Candidate delays in the bank, 0 to maxDelay quadratically spaced, 2 to 256">
      <Integer start="64"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="memory" valueReference="6" causality="parameter" variability="fixed" description="Time constant of forgetting, in seconds of excited data (nothing is forgotten at rest), &gt; 0">
      <Real unit="s" start="10.0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="fitTolerance" valueReference="7" causality="parameter" variability="fixed" description="Largest residual of a valid fit, as a fraction of the excited data's variance, &gt; 0">
      <Real start="0.01"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="gainTolerance" valueReference="8" causality="parameter" variability="fixed" description="Largest relative standard error of K in a valid fit, &gt; 0">
      <Real start="0.05"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="minExcitedTime" valueReference="9" causality="parameter" variability="fixed" description="Least excited data in memory for a valid fit, &gt;= 0">
      <Real unit="s" start="2.0"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="K0" valueReference="10" causality="parameter" variability="fixed" description="Model output before the first valid estimate: the gain, != 0">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="L0" valueReference="11" causality="parameter" variability="fixed" description="Model output before the first valid estimate: the delay, &gt;= 0">
      <Real unit="s" start="0.5"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="tau1_0" valueReference="12" causality="parameter" variability="fixed" description="Model output before the first valid estimate: the first time constant, &gt;= 0">
      <Real unit="s" start="1.0"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="tau2_0" valueReference="13" causality="parameter" variability="fixed" description="Model output before the first valid estimate: the second time constant, &gt;= 0">
      <Real unit="s" start="0.5"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="K" valueReference="14" causality="output" variability="discrete" initial="calculated" description="Identified SOPTD gain (eq. 2): the last valid estimate, or K0 before one">
      <Real/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="L" valueReference="15" causality="output" variability="discrete" initial="calculated" description="Identified SOPTD delay">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="tau1" valueReference="16" causality="output" variability="discrete" initial="calculated" description="Identified SOPTD time constant, the larger">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="tau2" valueReference="17" causality="output" variability="discrete" initial="calculated" description="Identified SOPTD time constant, the smaller">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="valid" valueReference="18" causality="output" variability="discrete" initial="calculated" description="true: the latest fit passed every check and is the model output; false: the last good model is held">
      <Boolean/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="identified" valueReference="19" causality="output" variability="discrete" initial="calculated" description="true once the model output comes from data (not K0, L0, tau1_0, tau2_0)">
      <Boolean/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="fitError" valueReference="20" causality="output" variability="continuous" initial="calculated" description="Residual of the latest fit over the variance of the excited data in memory (1: nothing explained)">
      <Real/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="gainError" valueReference="21" causality="output" variability="continuous" initial="calculated" description="Relative standard error of the latest fit's K (the confidence)">
      <Real/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="excitedTime" valueReference="22" causality="output" variability="continuous" initial="calculated" description="Excited data in memory, s (the measure of excitation; at most about memory)">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="r" valueReference="23" causality="input" variability="continuous" description="The loop's set-point (optional): a change starts a new experiment, the data before it keep 2 % of their weight; unconnected, only 5 s of rest starts one">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="startAtRest" valueReference="24" causality="parameter" variability="fixed" description="true: before the first step the process rested under u = uRest (a cold start, e.g. a plant simulated from its initial state), and the first step is identified; false: under the first u (a bumpless start), and the filters' first 12/bandwidth s are not fitted">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="uRest" valueReference="25" causality="parameter" variability="fixed" description="The input the process rested under before the first step, when startAtRest">
      <Real start="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="15" dependencies="" dependenciesKind=""/>
      <Unknown index="16" dependencies="" dependenciesKind=""/>
      <Unknown index="17" dependencies="" dependenciesKind=""/>
      <Unknown index="18" dependencies="" dependenciesKind=""/>
      <Unknown index="19" dependencies="" dependenciesKind=""/>
      <Unknown index="20" dependencies="" dependenciesKind=""/>
      <Unknown index="21" dependencies="" dependenciesKind=""/>
      <Unknown index="22" dependencies="" dependenciesKind=""/>
      <Unknown index="23" dependencies="" dependenciesKind=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="15" dependencies="3 4 5 6 7 8 9 10 11 12 13 14 25 26" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="16" dependencies="3 4 5 6 7 8 9 10 11 12 13 14 25 26" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="17" dependencies="3 4 5 6 7 8 9 10 11 12 13 14 25 26" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="18" dependencies="3 4 5 6 7 8 9 10 11 12 13 14 25 26" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="19" dependencies="3 4 5 6 7 8 9 10 11 12 13 14 25 26" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="20" dependencies="3 4 5 6 7 8 9 10 11 12 13 14 25 26" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="21" dependencies="3 4 5 6 7 8 9 10 11 12 13 14 25 26" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="22" dependencies="3 4 5 6 7 8 9 10 11 12 13 14 25 26" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="23" dependencies="3 4 5 6 7 8 9 10 11 12 13 14 25 26" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
