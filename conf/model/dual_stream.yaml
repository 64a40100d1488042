# Dual-stream Q-network with the defaults of panama.models.QNetConfig.
name: dual_stream
