# error: robots\[0\]\.agent\.params\.preference\.regions\[0\]\.rect: expected finite
robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {controller: coverage, params: {preference: {regions: [{rect: [3, 1, 0, 1], weight: 2}]}}}}]
