from setuptools import find_packages, setup

package_name = 'amslam_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='amslam developers',
    maintainer_email='amslam-dev@users.noreply.github.com',
    description='The ALFRED-style household simulator, its benchmark (scenes, tasks, expert, language, metrics) and sim_node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'sim_node = amslam_sim.sim_node:main',
        ],
    },
)
