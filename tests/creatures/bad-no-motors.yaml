name: Nobody
motors: []
