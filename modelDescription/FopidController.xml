<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="FopidController" guid="{09f0294b-59e2-09c9-f977-8bf8a4a9dad3}" description="RBF-scheduled PID / FOPID controller Kp + Ki/s^lambda + Kd s^mu (Das et al., 2011)" version="0.1.0" generationTool="fopid-fmu 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="FopidController" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="deg"/>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Parameter schedules and the supervisor's decisions"/>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusError" description="Errors"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="100.0" stepSize="0.05"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="r" valueReference="0" causality="input" variability="continuous" description="Set-point">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="y" valueReference="1" causality="input" variability="continuous" description="Measured process output">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="K" valueReference="2" causality="input" variability="discrete" description="Supervisor: gain of the process's SOPTD model">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="L" valueReference="3" causality="input" variability="discrete" description="Supervisor: delay of the SOPTD model">
      <Real unit="s" start="0.5"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="tau1" valueReference="4" causality="input" variability="discrete" description="Supervisor: first time constant of the SOPTD model">
      <Real unit="s" start="1.0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="tau2" valueReference="5" causality="input" variability="discrete" description="Supervisor: second time constant of the SOPTD model">
      <Real unit="s" start="0.5"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="w" valueReference="6" causality="input" variability="continuous" description="Measured scheduling variable (a flow, a load, a speed): with schedulingSource = 1 the process model at w comes from the design's operating points">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="u" valueReference="10" causality="output" variability="continuous" initial="calculated" description="Control signal Kp e + Ki D^-lambda e + Kd D^mu e (limited if limitOutput)">
      <Real/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="e" valueReference="11" causality="output" variability="continuous" initial="calculated" description="Control error r - y">
      <Real/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="Kp" valueReference="12" causality="output" variability="discrete" initial="calculated" description="Proportional gain in force">
      <Real/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="Ki" valueReference="13" causality="output" variability="discrete" initial="calculated" description="Integral gain in force">
      <Real/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="Kd" valueReference="14" causality="output" variability="discrete" initial="calculated" description="Derivative gain in force">
      <Real/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="lambda" valueReference="15" causality="output" variability="discrete" initial="calculated" description="Integral order in force">
      <Real/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="mu" valueReference="16" causality="output" variability="discrete" initial="calculated" description="Derivative order in force">
      <Real/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="inDomain" valueReference="40" causality="output" variability="discrete" initial="calculated" description="The SOPTD inputs lie in the scheduling map's training domain">
      <Boolean/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="fallback" valueReference="41" causality="output" variability="discrete" initial="calculated" description="The supervisor replaced the network's parameters (outside the domain, or the loop check failed)">
      <Boolean/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="Ms" valueReference="42" causality="output" variability="discrete" initial="calculated" description="Maximum sensitivity of the parameters in force with the SOPTD model (0 when unknown)">
      <Real/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="gainMargin" valueReference="43" causality="output" variability="discrete" initial="calculated" description="Gain margin of the parameters in force with the SOPTD model (1e300 when infinite, 0 when unknown)">
      <Real/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="phaseMargin" valueReference="44" causality="output" variability="discrete" initial="calculated" description="Phase margin of the parameters in force with the SOPTD model (1e300 when infinite, 0 when unknown)">
      <Real unit="deg"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="controllerType" valueReference="20" causality="parameter" variability="fixed" description="0 = PID (lambda = mu = 1), 1 = FOPID">
      <Integer min="0" max="1" start="1"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="scheduling" valueReference="21" causality="parameter" variability="fixed" description="Parameters from the RBF network of the SOPTD inputs (true) or the fixed_* parameters (false)">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="fixed_Kp" valueReference="22" causality="parameter" variability="tunable" description="Kp when scheduling is off">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="fixed_Ki" valueReference="23" causality="parameter" variability="tunable" description="Ki when scheduling is off">
      <Real start="0.5"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="fixed_Kd" valueReference="24" causality="parameter" variability="tunable" description="Kd when scheduling is off">
      <Real start="0.1"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="fixed_lambda" valueReference="25" causality="parameter" variability="tunable" description="lambda when scheduling is off (FOPID)">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="fixed_mu" valueReference="26" causality="parameter" variability="tunable" description="mu when scheduling is off (FOPID)">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="approximation" valueReference="27" causality="parameter" variability="fixed" description="Fractional operators: 0 = Oustaloup, 1 = Grunwald-Letnikov">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="oustaloupN" valueReference="28" causality="parameter" variability="fixed" description="Oustaloup: 2N+1 zero-pole pairs">
      <Integer min="1" max="20" start="5"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="wLow" valueReference="29" causality="parameter" variability="fixed" description="Oustaloup: lower band edge">
      <Real unit="rad/s" start="0.001"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="wHigh" valueReference="30" causality="parameter" variability="fixed" description="Oustaloup: upper band edge; 0 = 2/sampleStep">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="glMemory" valueReference="31" causality="parameter" variability="fixed" description="Grunwald-Letnikov: memory length">
      <Real unit="s" start="10.0"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="limitOutput" valueReference="32" causality="parameter" variability="fixed" description="Clamp u to [uMin, uMax] with anti-windup">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="uMin" valueReference="33" causality="parameter" variability="fixed" description="Lower limit of u">
      <Real start="-100.0"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="uMax" valueReference="34" causality="parameter" variability="fixed" description="Upper limit of u">
      <Real start="100.0"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="bumpless" valueReference="35" causality="parameter" variability="fixed" description="Keep u continuous when the parameters change: scheduled on w, u as a whole; on the SOPTD inputs (a new model comes in a jump, often with a set-point step), the integral's share, and u moves by the new gains' proportional and derivative shares of the error now">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="sampleStep" valueReference="36" causality="parameter" variability="fixed" description="The controller's sample period: inputs sampled and u held at t0 + k sampleStep, for any communication step">
      <Real unit="s" start="0.05"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="network" valueReference="37" causality="parameter" variability="fixed" description="0 = the generalizing map (schedule.json), 1 = the paper's exact RBF network (rbf.json)">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="supervisor" valueReference="38" causality="parameter" variability="fixed" description="Check every schedule (domain, stability, margins, Ms) and fall back to a robust SIMC controller when it fails">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="action" valueReference="39" causality="parameter" variability="fixed" description="1 = reverse acting (u rises while y is below r: a process whose output rises with u, K &gt; 0), -1 = direct acting (a process whose output falls as u rises, K &lt; 0: cooling, a valve that closes on signal)">
      <Integer min="-1" max="1" start="1"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="monitor" valueReference="46" causality="parameter" variability="fixed" description="Performance monitor: watch the control error for a growing or sustained oscillation, and u for a limit cycle between its limits, and quarter the gains in force at each alarm (bumpless), until the SOPTD inputs change; after a chain of alarms a calm loop gets the gains back a step at a time, up to the first alarm's quarter">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="monitorAlarm" valueReference="47" causality="output" variability="discrete" initial="calculated" description="The performance monitor fired: the gains in force are the schedule's times monitorBackoff">
      <Boolean/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="monitorBackoff" valueReference="48" causality="output" variability="discrete" initial="calculated" description="The factor the monitor put on the gains (1 until it fires, a quarter of it at each alarm, at least 1/256; four times it when the loop is calm, at most 1/4)">
      <Real/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="schedulingSource" valueReference="45" causality="parameter" variability="fixed" description="What the schedule follows: 0 = the SOPTD inputs K, L, tau1, tau2; 1 = the measured w, through the design's points (resources/scheduling.json; parameter changes bumpless)">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="8" dependencies="1 2 3 4 5 6 7" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="9" dependencies="1 2" dependenciesKind="dependent dependent"/>
      <Unknown index="10" dependencies="3 4 5 6 7" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="11" dependencies="3 4 5 6 7" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="12" dependencies="3 4 5 6 7" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="13" dependencies="3 4 5 6 7" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="14" dependencies="3 4 5 6 7" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="15" dependencies="3 4 5 6 7" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="16" dependencies="3 4 5 6 7" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="17" dependencies="3 4 5 6 7" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="18" dependencies="3 4 5 6 7" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="19" dependencies="3 4 5 6 7" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="41" dependencies="" dependenciesKind=""/>
      <Unknown index="42" dependencies="" dependenciesKind=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="8" dependencies="1 2 3 4 5 6 7 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 43" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="9" dependencies="1 2 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 43" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="10" dependencies="3 4 5 6 7 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 43" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="11" dependencies="3 4 5 6 7 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 43" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="12" dependencies="3 4 5 6 7 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 43" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="13" dependencies="3 4 5 6 7 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 43" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="14" dependencies="3 4 5 6 7 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 43" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="15" dependencies="3 4 5 6 7 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 43" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="16" dependencies="3 4 5 6 7 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 43" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="17" dependencies="3 4 5 6 7 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 43" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="18" dependencies="3 4 5 6 7 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 43" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="19" dependencies="3 4 5 6 7 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 43" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="41" dependencies="20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 43" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="42" dependencies="20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 43" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
