"""What runs beside the requests: the robots' writer, the stream and its fan-out."""
