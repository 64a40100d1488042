# PANAMA: D-Net on (SINR channel, network reward, link metrics), default deployment.
network: true
wireless: {}
