description: Scripted open-loop baseline from the noisy calibration, nominal grasp and known receptacle pose.
