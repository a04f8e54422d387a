"""Vehicle throughput, interleaved: the Python model (compiled and interpreted) against the
FMU, medians of repeated 10 ms-step runs and the ratio to the FMU measured side by side."""

from vehicle.factory import make_vehicle
from vehicle.throughput import interleaved_medians
from vehicle.twotrack import TwoTrackVehicle

SIM_SECONDS = 5.0
REPEATS = 7


def main() -> None:
    vehicles = {
        "twotrack-fmu": make_vehicle("twotrack-fmu"),
        "twotrack": make_vehicle("twotrack"),
        "twotrack (interpreted)": TwoTrackVehicle(compiled=False),
    }
    try:
        medians, ratios = interleaved_medians(vehicles, SIM_SECONDS, REPEATS)
    finally:
        for vehicle in vehicles.values():
            vehicle.close()
    for name, rate in medians.items():
        print(f"{name:24s} {rate:10.0f} steps/s  {ratios[name]:6.3f} x the FMU")


if __name__ == "__main__":
    main()
