# inference: being written
