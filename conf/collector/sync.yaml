# Every batch gathers all workers' shares (MultiSyncCollector).
kind: sync
