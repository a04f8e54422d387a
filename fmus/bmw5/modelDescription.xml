<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="bmw5_twotrack"
  guid="{6f1c2b7e-5a3d-4c1e-9b0a-3e5d7c2a9f41}"
  description="BMW-5-like two-track vehicle: Magic Formula tyres, load transfer, Ackermann steering, RWD, ABS, traction control, 1 ms internal substeps"
  generationTool="frenet-mpc-testbench fmus.build"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="bmw5_twotrack"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="1"><BaseUnit/></Unit>
  </UnitDefinitions>

  <DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="0.01"/>

  <ModelVariables>
    <!-- 1 --><ScalarVariable name="steering_wheel_angle" valueReference="0" causality="input" variability="continuous" description="steering-wheel angle, positive to the left"><Real unit="rad" start="0.0"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="accel_pedal" valueReference="1" causality="input" variability="continuous" description="accelerator pedal 0..1"><Real unit="1" min="0.0" max="1.0" start="0.0"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="brake_pedal" valueReference="2" causality="input" variability="continuous" description="brake pedal 0..1"><Real unit="1" min="0.0" max="1.0" start="0.0"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="x" valueReference="10" causality="output" variability="continuous" initial="calculated" description="CoG position, world frame"><Real unit="m"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="y" valueReference="11" causality="output" variability="continuous" initial="calculated" description="CoG position, world frame"><Real unit="m"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="yaw" valueReference="12" causality="output" variability="continuous" initial="calculated" description="yaw angle"><Real unit="rad"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="vx" valueReference="13" causality="output" variability="continuous" initial="calculated" description="longitudinal velocity, body frame"><Real unit="m/s"/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="vy" valueReference="14" causality="output" variability="continuous" initial="calculated" description="lateral velocity, body frame"><Real unit="m/s"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="yaw_rate" valueReference="15" causality="output" variability="continuous" initial="calculated" description="yaw rate"><Real unit="rad/s"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="ax" valueReference="16" causality="output" variability="continuous" initial="calculated" description="longitudinal acceleration at the CoG, body frame"><Real unit="m/s2"/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="ay" valueReference="17" causality="output" variability="continuous" initial="calculated" description="lateral acceleration at the CoG, body frame (vy_dot + vx r)"><Real unit="m/s2"/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="road_wheel_angle" valueReference="18" causality="output" variability="continuous" initial="calculated" description="mean of the two front road-wheel angles"><Real unit="rad"/></ScalarVariable>
    <!-- 13 --><ScalarVariable name="x0" valueReference="100" causality="parameter" variability="fixed" initial="exact" description="initial x"><Real unit="m" start="0.0"/></ScalarVariable>
    <!-- 14 --><ScalarVariable name="y0" valueReference="101" causality="parameter" variability="fixed" initial="exact" description="initial y"><Real unit="m" start="0.0"/></ScalarVariable>
    <!-- 15 --><ScalarVariable name="yaw0" valueReference="102" causality="parameter" variability="fixed" initial="exact" description="initial yaw"><Real unit="rad" start="0.0"/></ScalarVariable>
    <!-- 16 --><ScalarVariable name="vx0" valueReference="103" causality="parameter" variability="fixed" initial="exact" description="initial speed (wheels spinning to match)"><Real unit="m/s" start="0.0"/></ScalarVariable>
    <!-- 17 --><ScalarVariable name="mass" valueReference="110" causality="parameter" variability="tunable" initial="exact" description="total vehicle mass"><Real unit="kg" start="1564.0"/></ScalarVariable>
    <!-- 18 --><ScalarVariable name="steering_ratio" valueReference="111" causality="parameter" variability="tunable" initial="exact" description="steering-wheel to road-wheel ratio"><Real unit="1" start="13.0"/></ScalarVariable>
    <!-- 19 --><ScalarVariable name="mu" valueReference="112" causality="parameter" variability="tunable" initial="exact" description="tyre friction scaling (both axles)"><Real unit="1" start="1.0"/></ScalarVariable>
    <!-- 20 --><ScalarVariable name="abs" valueReference="113" causality="parameter" variability="tunable" initial="exact" description="ABS: 1 on, 0 off (unmodulated brakes)"><Real unit="1" min="0.0" max="1.0" start="1.0"/></ScalarVariable>
    <!-- 21 --><ScalarVariable name="tcs" valueReference="114" causality="parameter" variability="tunable" initial="exact" description="traction control: 1 on, 0 off (unlimited drive torque)"><Real unit="1" min="0.0" max="1.0" start="1.0"/></ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
