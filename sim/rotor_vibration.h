#pragma once
// Rotor vibration on simulated IMU readings: the harmonic model of VibrationConfig
// (sim/flight_config.h), evaluated at each sample's time along the flight.

#include <vector>

#include "core/sensor_types.h"
#include "sim/flight_config.h"
#include "sim/imu_simulator.h"
#include "sim/trajectory.h"

namespace perch::sim {

// Adds the vibration of `config` (enabled()) to `samples`, whose t_ns are flight times in
// increasing order. Draws the phases, then the rotor-speed drift, from `random`.
void AddRotorVibration(const VibrationConfig& config, const FlightTrajectory& trajectory,
                       Random* random, std::vector<core::ImuSample>* samples);

}  // namespace perch::sim
