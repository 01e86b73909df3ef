<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="CLqr"
  guid="{5b0c2f1e-8a43-4d6e-9c1a-7f3e2d9b6a10}"
  description="tau_ref = -(K_1 theta_b + K_2 theta_p + K_3 omega_b + K_4 omega_p), written in C"
  author="a user"
  generationTool="written by hand (lqr.c)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="c_lqr"
    canHandleVariableCommunicationStepSize="true"
    canNotUseMemoryManagementFunctions="true"
    canBeInstantiatedOnlyOncePerProcess="false"/>

  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.m/rad"><BaseUnit kg="1" m="2" s="-2" rad="-1"/></Unit>
    <Unit name="N.m.s/rad"><BaseUnit kg="1" m="2" s="-1" rad="-1"/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logStatusError" description="a call the FMU refuses"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="5" stepSize="0.001"/>

  <ModelVariables>
    <!-- 1 --><ScalarVariable name="theta_b" valueReference="0" causality="input" variability="continuous"
                description="the bicycle's tilt"><Real unit="rad" start="0"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="theta_p" valueReference="1" causality="input" variability="continuous"
                description="the pendulum's angle relative to the frame"><Real unit="rad" start="0"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="omega_b" valueReference="2" causality="input" variability="continuous"
                description="the rate of theta_b"><Real unit="rad/s" start="0"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="omega_p" valueReference="3" causality="input" variability="continuous"
                description="the rate of theta_p"><Real unit="rad/s" start="0"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="tau_ref" valueReference="4" causality="output" variability="continuous"
                initial="calculated" description="the torque asked of the drive: 0 until the first step, then held over each step"><Real unit="N.m"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="K_1" valueReference="5" causality="parameter" variability="tunable"
                description="gain on theta_b"><Real unit="N.m/rad" start="0"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="K_2" valueReference="6" causality="parameter" variability="tunable"
                description="gain on theta_p"><Real unit="N.m/rad" start="0"/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="K_3" valueReference="7" causality="parameter" variability="tunable"
                description="gain on omega_b"><Real unit="N.m.s/rad" start="0"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="K_4" valueReference="8" causality="parameter" variability="tunable"
                description="gain on omega_p"><Real unit="N.m.s/rad" start="0"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="mode" valueReference="0" causality="output" variability="discrete"
                initial="calculated" description="always 1: balancing"><Integer/></ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies=""/>
      <Unknown index="10" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5" dependencies=""/>
      <Unknown index="10" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
