#!/usr/bin/env python3
"""OpenSense's own IMU inverse kinematics of an OpenSense folder, timed, for
`stride bench opensense` to put beside stride's fit of the same frames.

    pip install opensim==4.6
    python3 host/scripts/opensense_ik_time.py FOLDER SCRATCH RUNS

FOLDER holds the Xsens exports (in FOLDER/IMUData), the XsensDataReaderSettings, IMUPlacer
and IMUInverseKinematicsTool setups and the model the placer names. The exports are copied
into SCRATCH cut to the shortest file's rows (OpenSim 4.6's reader refuses files of unequal
length; row k is the same instant in every file), read into an orientations file, the model
calibrated on the first frame, and the IK run RUNS times over the IK setup's time range. Prints
one JSON line: {"opensim": version, "frames": n, "wall_s": [per run], "cpu_s": [per run]}.
"""
import glob
import json
import math
import os
import shutil
import sys
import time
import xml.etree.ElementTree as ET

import opensim as osim


def root_holding(folder, tag):
    for path in sorted(glob.glob(os.path.join(folder, "*.xml"))):
        if ET.parse(path).getroot().find(".//" + tag) is not None:
            return path, ET.parse(path).getroot().find(".//" + tag)
    sys.exit(f"{folder}: no .xml holding <{tag}>")


def main(folder, scratch, runs):
    mapping_path, _ = root_holding(folder, "XsensDataReaderSettings")
    _, placer = root_holding(folder, "IMUPlacer")
    _, ik = root_holding(folder, "IMUInverseKinematicsTool")
    t0, t1 = (float(v) for v in ik.findtext("time_range").split())
    rotation = [float(v) for v in placer.findtext("sensor_to_opensim_rotations").split()]
    model_file = os.path.join(folder, placer.findtext("model_file").strip())

    os.makedirs(os.path.join(scratch, "IMUData"), exist_ok=True)
    exports = sorted(glob.glob(os.path.join(folder, "IMUData", "*.txt")))
    texts = [open(p).read().splitlines() for p in exports]
    header = [sum(1 for l in t if l.startswith("//")) + 1 for t in texts]
    rows = min(len(t) - h for t, h in zip(texts, header))
    for path, text, h in zip(exports, texts, header):
        with open(os.path.join(scratch, "IMUData", os.path.basename(path)), "w") as f:
            f.write("\n".join(text[: h + rows]) + "\n")
    shutil.copy(mapping_path, scratch)
    shutil.copy(model_file, scratch)
    os.chdir(scratch)

    settings = osim.XsensDataReaderSettings(os.path.basename(mapping_path))
    reader = osim.XsensDataReader(settings)
    tables = reader.read("IMUData" + os.sep)
    orientations = settings.get_trial_prefix() + "_orientations.sto"
    osim.STOFileAdapterQuaternion.write(reader.getOrientationsTable(tables), orientations)

    placer_tool = osim.IMUPlacer()
    placer_tool.set_model_file(os.path.basename(model_file))
    placer_tool.set_orientation_file_for_calibration(orientations)
    placer_tool.set_sensor_to_opensim_rotations(osim.Vec3(*rotation))
    placer_tool.set_base_imu_label(placer.findtext("base_imu_label").strip())
    placer_tool.set_base_heading_axis(placer.findtext("base_heading_axis").strip())
    placer_tool.run(False)
    placer_tool.getCalibratedModel().printToXML("calibrated.osim")

    wall, cpu = [], []
    for _ in range(runs):
        tool = osim.IMUInverseKinematicsTool()
        tool.set_model_file("calibrated.osim")
        tool.set_orientations_file(orientations)
        tool.set_sensor_to_opensim_rotations(osim.Vec3(*rotation))
        tool.set_time_range(0, t0)
        tool.set_time_range(1, t1)
        tool.set_results_directory("IKResults")
        w, c = time.perf_counter(), time.process_time()
        tool.run(False)
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    # The frames the IK wrote: its .mot's rows.
    mot = [p for p in glob.glob(os.path.join("IKResults", "*.mot"))][0]
    lines = open(mot).read().splitlines()
    frames = len(lines) - lines.index("endheader") - 2
    print(json.dumps({
        "opensim": osim.GetVersionAndDate(),
        "frames": frames,
        "wall_s": wall,
        "cpu_s": cpu,
    }))


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]))
