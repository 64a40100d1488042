# Worker processes run ahead while the learner trains (MultiAsyncCollector).
kind: async
