# error: runtime\.signing\.key_env: .*TESTBED_TEST_KEY_THAT_IS_NOT_SET is not set
runtime: {signing: {enabled: true, key: env, key_env: TESTBED_TEST_KEY_THAT_IS_NOT_SET}}
robots: [{id: r0, pose: [1, 1, 0], drive: agent}]
