"""The PyBullet side: building the world and stepping it with the robots' firmware."""
